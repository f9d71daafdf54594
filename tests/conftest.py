"""Test-wide environment: set before any test module imports jax or mujoco."""

from research.env import configure

configure()
