"""The GCW weight, targets, bands and the MPH loss against hand values and a plain numpy version."""

import math

import jax.numpy as jnp
import numpy as np
import pytest

from research.loss import band, decode, decode_heads, gcw, head_spec, mph_loss, targets
from research.model.config import ModelConfig

MPH = head_spec(ModelConfig())  # Table I
SPH = head_spec(ModelConfig(name="det_sph"))


def weights(distances):
    return np.asarray(gcw(jnp.asarray(distances, jnp.float32), MPH))


def test_table_one_defaults():
    assert MPH.mu == (0.008, 0.024, 0.048, 0.096) and MPH.sigma == (0.008, 0.008, 0.016, 0.032)
    assert MPH.alpha == (1.6, 1.0, 1.0, 1.0)
    assert np.allclose(MPH.gain, [125, 1 / 0.024, 1 / 0.048, 1 / 0.096])


def test_gcw_hand_values():
    at_zero = weights([0.0])[0]
    # Heads 2-4: zero distance is 3 sigma away with alpha 1: e^(1/2) e^(-9/2) = e^-4.
    assert np.allclose(at_zero[1:], math.exp(-4), rtol=1e-5)
    # Head 1: zero is 1 sigma away, alpha 1.6: e^(1.28) e^(-1.28) = 1.
    assert np.isclose(at_zero[0], 1.0)
    # Head 1 at 2 sigma (0.024 m): e^(1.28 - 0.5 * 3.2^2) = e^-3.84.
    assert np.isclose(weights([0.024])[0, 0], math.exp(-3.84), rtol=1e-5)


def test_gcw_is_one_inside_each_band_and_continuous_at_edges():
    for h, (mu, sigma) in enumerate(zip(MPH.mu, MPH.sigma)):
        inside = np.linspace(mu - sigma, mu + sigma, 11)
        assert np.allclose(weights(inside)[:, h], 1.0, atol=1e-5)
        for edge in (mu - sigma, mu + sigma):
            near = weights([edge - 1e-7, edge + 1e-7])[:, h]
            assert abs(near[0] - near[1]) < 1e-4
    outside = weights([MPH.mu[3] + 2 * MPH.sigma[3]])[0, 3]
    assert outside < 1.0


def test_single_head_gcw_is_one_everywhere():
    assert np.allclose(np.asarray(gcw(jnp.asarray([0.0, 0.01, 0.5, 3.0]), SPH)), 1.0)


def test_bands_and_targets():
    d = jnp.asarray([0.0, 0.0159, 0.0161, 0.05, 0.127, 0.5])
    assert np.asarray(band(d, MPH)).tolist() == [0, 0, 1, 2, 3, 3]
    assert np.asarray(band(d, SPH)).tolist() == [0] * 6
    t = np.asarray(targets(jnp.asarray([[0.004, -0.1, 0.0]]), MPH))
    assert np.allclose(t[0, 0], [0.5, -3, 0]) and np.allclose(t[0, 3], [0.004 / 0.096, -0.1 / 0.096, 0], rtol=1e-5)
    assert np.allclose(np.asarray(targets(jnp.asarray([[0.004, -0.2, 0.0]]), SPH))[0, 0], [0.08, -3, 0])


def numpy_loss(offset, logits, label, mu, sigma, alpha, k):
    """The paper's eq. (L), written out with loops, for the default heads."""
    total = 0.0
    for i in range(len(label)):
        r = np.linalg.norm(label[i])
        hot = len(mu) - 1
        for h in range(len(mu)):
            if mu[h] - sigma[h] <= r < mu[h] + sigma[h]:
                hot = h
        p = np.exp(logits[i] - logits[i].max())
        p /= p.sum()
        dist = 0.0
        for h in range(len(mu)):
            w = min(math.exp(alpha[h] ** 2 / 2) * math.exp(-0.5 * (alpha[h] * (r - mu[h]) / sigma[h]) ** 2), 1.0)
            d_o = np.clip(label[i] / mu[h], -3, 3)
            dist += w * np.mean(np.abs(d_o - offset[i, h]))
        total += -math.log(p[hot]) + k * dist
    return total / len(label)


@pytest.mark.parametrize("seed", [0, 1])
def test_loss_equals_numpy(seed):
    rng = np.random.default_rng(seed)
    n = 16
    label = (rng.normal(size=(n, 3)) * rng.choice([0.003, 0.01, 0.03, 0.08], size=(n, 1))).astype(np.float32)
    out = {"offset": rng.normal(size=(n, 4, 3)).astype(np.float32), "logits": rng.normal(size=(n, 4)).astype(np.float32)}
    loss, _ = mph_loss({k: jnp.asarray(v) for k, v in out.items()}, jnp.asarray(label), MPH, k=2.0)
    expected = numpy_loss(out["offset"], out["logits"], label, MPH.mu, MPH.sigma, MPH.alpha, 2.0)
    assert np.isclose(float(loss), expected, rtol=1e-5)


def test_weighted_loss_ignores_padding():
    out = {"offset": jnp.ones((3, 4, 3)), "logits": jnp.zeros((3, 4))}
    label = jnp.asarray([[0.01, 0, 0], [0.05, 0, 0], [1e3, 1e3, 1e3]])
    loss, _ = mph_loss(out, label, MPH, 1.0, weight=jnp.asarray([1.0, 1.0, 0.0]))
    expected, _ = mph_loss({k: v[:2] for k, v in out.items()}, label[:2], MPH, 1.0)
    assert np.isclose(float(loss), float(expected))


def test_decoding_picks_most_confident_head_in_metres():
    offset = np.zeros((1, 4, 3), np.float32)
    offset[0, 2] = [1.0, -0.5, 0.25]
    out = {"offset": jnp.asarray(offset), "logits": jnp.asarray([[0.0, 1.0, 5.0, 2.0]])}
    assert np.allclose(np.asarray(decode(out, MPH)), [[0.048, -0.024, 0.012]], rtol=1e-6)
    assert np.asarray(decode_heads(out, MPH)).shape == (1, 4, 3)
    sph = {"offset": jnp.asarray([[[2.0, 0, 0]]]), "logits": jnp.zeros((1, 1))}
    assert np.allclose(np.asarray(decode(sph, SPH)), [[0.1, 0, 0]])
