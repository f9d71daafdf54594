#!/usr/bin/env bash
# One set-up for a fresh machine: the system libraries headless rendering needs, a virtual
# environment in .venv, and the project installed into it with its pinned dependencies.
# Safe to run again: each step is skipped when already done.
#
#   EXTRAS=cuda bash scripts/setup.sh     also jax's CUDA build (pyproject.toml's `cuda` extra), for a
#                                         machine with an NVIDIA GPU and its driver
set -euo pipefail
cd "$(dirname "$0")/.."

requested=${EXTRAS:-}
known=$(sed -n '/^\[project.optional-dependencies\]/,/^\[/s/^\([a-z0-9_-]*\) = .*/\1/p' pyproject.toml)
extras=dev
for extra in ${requested//,/ }; do
  grep -qx "$extra" <<< "$known" || {
    echo "setup: EXTRAS=$requested: pyproject.toml has no extra '$extra' (it has: $(echo $known))" >&2; exit 2; }
  [ "$extra" = dev ] || extras+=",$extra"
done

# Headless OpenGL for MuJoCo's classic renderer (EGL on Mesa; OSMesa as a fallback).
need=()
for pkg in libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1 libopengl0 libosmesa6; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
  if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    echo "setup: installing ${need[*]}"
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
  else
    echo "setup: missing system packages ${need[*]} (install them with apt-get as root)" >&2
  fi
fi

PYTHON=${PYTHON:-python3.11}
command -v "$PYTHON" >/dev/null 2>&1 || PYTHON=python3
if [ ! -x .venv/bin/python ]; then
  "$PYTHON" -m venv .venv
fi
stamp=.venv/.installed-$( (cat pyproject.toml; echo "$extras") | sha1sum | cut -c1-12)
if [ ! -f "$stamp" ]; then
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -e ".[$extras]"
  touch "$stamp"
fi
echo "setup: ready (.venv, $(.venv/bin/python --version))"
