"""Every registered network: output shapes, decoding into metres, options (shared backbone, bf16,
local backbone weights), and clear errors."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from flax import nnx

from research.config import load_config
from research.loss import decode, head_spec
from research.model import registry
from research.model.config import MODEL_NAMES, TINY
from research.model.weights import save_backbone

H, W = 24, 32


@nnx.jit
def forward(net, head, torso, angles, rngs=None):
    """Jitted call (one compile instead of one per op); `rngs` turns dropout on."""
    return net(head, torso, angles, rngs=rngs)


def tiny(*overrides):
    return load_config(None, [*TINY, *overrides]).model


def inputs(batch=2, seed=0):
    rng = np.random.default_rng(seed)
    img = lambda: jnp.asarray(rng.integers(0, 256, (batch, H, W, 3), dtype=np.uint8))  # noqa: E731
    return img(), img(), jnp.asarray(rng.normal(0, 0.2, (batch, 2)), jnp.float32)


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_shapes_and_decoding(name):
    cfg = tiny(f"model.name={name}")
    net = registry.build(cfg, (H, W), registry.init_rngs(0))
    out = forward(net, *inputs())
    n = 4 if name == "det_mph" else 1
    assert out["offset"].shape == (2, n, 3) and out["logits"].shape == (2, n)
    assert out["offset"].dtype == jnp.float32
    metres = decode(out, head_spec(cfg))
    assert metres.shape == (2, 3) and np.all(np.isfinite(np.asarray(metres)))


def test_inference_is_deterministic_and_dropout_is_not():
    net = registry.build(tiny("model.dropout=0.5"), (H, W), registry.init_rngs(0))
    x = inputs()
    assert np.array_equal(forward(net, *x)["offset"], forward(net, *x)["offset"])
    assert not np.allclose(forward(net, *x, nnx.Rngs(dropout=1))["offset"], forward(net, *x)["offset"])


def test_samples_do_not_interact():
    """GroupNorm: a sample's output does not depend on the rest of the batch."""
    net = registry.build(tiny(), (H, W), registry.init_rngs(0))
    head, torso, angles = inputs(batch=3)
    full = forward(net, head, torso, angles)["offset"]
    alone = forward(net, head[:1], torso[:1], angles[:1])["offset"]
    assert np.allclose(full[:1], alone, atol=1e-5)


def test_shared_backbone_has_fewer_parameters():
    count = lambda cfg: sum(x.size for x in jax.tree.leaves(nnx.state(registry.build(cfg, (H, W), registry.init_rngs(0)))))  # noqa: E731
    assert count(tiny("model.share_backbone=true")) < count(tiny())


def test_bfloat16_compute_keeps_float32_params_and_outputs():
    net = registry.build(tiny("model.compute_dtype=bfloat16"), (H, W), registry.init_rngs(0))
    assert {x.dtype for x in jax.tree.leaves(nnx.state(net))} == {jnp.dtype(jnp.float32)}
    out = forward(net, *inputs())
    assert out["offset"].dtype == jnp.float32 and np.all(np.isfinite(np.asarray(out["offset"])))


def test_pretrained_backbone_round_trip_and_errors(tmp_path):
    source = registry.build(tiny(), (H, W), registry.init_rngs(1))
    path = tmp_path / "resnet.npz"
    save_backbone(source.backbones[0], path)
    net = registry.build(tiny(f"model.pretrained_backbone={path}"), (H, W), registry.init_rngs(0))
    for backbone in net.backbones:
        assert np.array_equal(backbone.stem.kernel[...], source.backbones[0].stem.kernel[...])
    with pytest.raises(FileNotFoundError, match="missing.npz"):
        registry.build(tiny(f"model.pretrained_backbone={tmp_path / 'missing.npz'}"), (H, W), registry.init_rngs(0))
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="bad.npz"):
        registry.build(tiny(f"model.pretrained_backbone={tmp_path / 'bad.npz'}"), (H, W), registry.init_rngs(0))
    with pytest.raises(ValueError, match="resnet.npz.*shape"):
        registry.build(tiny(f"model.pretrained_backbone={path}", "model.base_width=16"), (H, W), registry.init_rngs(0))


def test_default_det_mph_feature_grid():
    """ResNet18 on 240x320 gives an 8x10 grid: 2 * 80 image tokens + 1 angle token."""
    net = nnx.eval_shape(lambda: registry.build(load_config().model, (240, 320), registry.init_rngs(0)))
    assert net.backbones[0].feature_shape((240, 320)) == (8, 10)
    assert len(net.backbones) == 2 and len(net.encoder) == 4 and net.queries.shape == (4, 256)


def test_attention_backend_choice():
    from research.model.transformer import attention_backend

    assert attention_backend("auto", jnp.bfloat16, 32) == ("cudnn" if jax.default_backend() == "gpu" else "xla")
    assert attention_backend("auto", jnp.float32, 32) == "xla"
    assert attention_backend("cudnn", jnp.float32, 32) == "cudnn"


@pytest.mark.parametrize("shape", [(24, 32), (23, 31)])  # even and odd image sizes
def test_space_to_depth_stem_is_the_same_convolution(shape):
    """The rearranged 4x4 convolution equals the 7x7 stride-2 one on the same kernel, and a whole network
    built with model.stem=space_to_depth gives the outputs of the same parameters with the plain stem."""
    from research.model.resnet import space_to_depth_conv

    rng = np.random.default_rng(0)
    x = jnp.asarray(rng.normal(size=(2, *shape, 3)), jnp.float32)
    kernel = jnp.asarray(rng.normal(size=(7, 7, 3, 5)), jnp.float32)
    plain = jax.lax.conv_general_dilated(x, kernel, (2, 2), ((3, 3), (3, 3)), dimension_numbers=("NHWC", "HWIO", "NHWC"),
                                         precision="highest")
    with jax.default_matmul_precision("highest"):
        rearranged = space_to_depth_conv(x, kernel)
    assert rearranged.shape == plain.shape == (2, -(-shape[0] // 2), -(-shape[1] // 2), 5)
    np.testing.assert_allclose(rearranged, plain, atol=1e-4, rtol=1e-5)

    conv_net = registry.build(tiny(), (H, W), registry.init_rngs(0))
    s2d_net = registry.build(tiny("model.stem=space_to_depth"), (H, W), registry.init_rngs(0))
    nnx.update(s2d_net, nnx.state(conv_net))
    a, b = forward(conv_net, *inputs()), forward(s2d_net, *inputs())
    np.testing.assert_allclose(a["offset"], b["offset"], atol=1e-4)
    np.testing.assert_allclose(a["logits"], b["logits"], atol=1e-4)


@pytest.mark.parametrize("overrides", [("model.name=det_mph",), ("model.name=det_sph", "model.stem=space_to_depth"),
                                       ("model.name=resnet_mlp",), ("model.name=det_mph", "model.share_backbone=true")])
def test_fused_for_inference_is_the_same_function(overrides):
    """fuse_for_inference (both cameras through one block-diagonal backbone, one matmul per attention's
    projections) leaves the outputs unchanged, with fewer parameter arrays; the unfused network still works."""
    net = registry.build(tiny(*overrides), (H, W), registry.init_rngs(0))
    # Random GroupNorm scales and biases (initialised to 1 and 0), so that swapped cameras would show.
    for i, (_, var) in enumerate(nnx.iter_graph(net)):
        if isinstance(var, nnx.Param) and var.ndim == 1:
            var[...] = jax.random.normal(jax.random.key(i), var.shape)
    x = inputs(seed=3)
    before = forward(net, *x)
    leaves_before = len(jax.tree.leaves(nnx.state(net)))
    graphdef, state = nnx.split(net)
    fused = nnx.merge(graphdef, state)
    fused.fuse_for_inference()
    fused.fuse_for_inference()  # a second call changes nothing
    assert len(fused.backbones) == 1 and fused.backbones[0].cameras == 2
    assert len(jax.tree.leaves(nnx.state(fused))) < leaves_before
    after = forward(fused, *x)
    np.testing.assert_allclose(after["offset"], before["offset"], atol=1e-5)
    np.testing.assert_allclose(after["logits"], before["logits"], atol=1e-5)
    np.testing.assert_array_equal(forward(net, *x)["offset"], before["offset"])  # the original is untouched


def test_fuse_resnets_needs_one_configuration():
    from research.model.resnet import ResNet, fuse_resnets

    a = ResNet([1], 8, 4, jnp.float32, nnx.Rngs(0))
    with pytest.raises(ValueError, match="one configuration"):
        fuse_resnets([a, ResNet([1], 16, 4, jnp.float32, nnx.Rngs(0))])


def test_jit_forward_fused_matches_as_trained():
    """The deployed forward pass (what the Predictor runs: fused on a GPU, as trained on a CPU) gives the same
    offsets, confidences and chosen heads either way."""
    from research.train.predictor import jit_forward

    cfg = tiny()
    graphdef, params = nnx.split(registry.build(cfg, (H, W), registry.init_rngs(2)))
    head, torso, angles = (np.asarray(x) for x in inputs(seed=4))
    plain, fused = (jit_forward(graphdef, params, head_spec(cfg), fuse)(head, torso, angles) for fuse in (False, True))
    np.testing.assert_allclose(fused["offset_heads"], plain["offset_heads"], atol=1e-6)
    np.testing.assert_allclose(fused["confidence"], plain["confidence"], atol=1e-6)
    np.testing.assert_array_equal(fused["head"], plain["head"])


@pytest.mark.parametrize("name", MODEL_NAMES)
def test_every_network_reads_the_fovea_windows_fused_or_not(name):
    """Built with a fovea, each network's output depends on the windows and on their centres, and
    fuse_for_inference leaves that function unchanged (the deployed one is the trained one)."""
    net = registry.build(tiny(f"model.name={name}"), (H, W), registry.init_rngs(0), fovea=True)
    rng = np.random.default_rng(5)
    window = lambda: jnp.asarray(rng.integers(0, 256, (2, 16, 16, 3), dtype=np.uint8))  # noqa: E731
    fovea = {"fovea_head": window(), "fovea_torso": window(),
             "fovea_centre": jnp.asarray(rng.uniform(-1, 1, (2, 4)), jnp.float32)}
    call = nnx.jit(lambda net, x, f: net(*x, fovea=f))
    x = inputs(seed=4)
    out = call(net, x, fovea)
    n = 4 if name == "det_mph" else 1
    assert out["offset"].shape == (2, n, 3) and np.all(np.isfinite(np.asarray(out["offset"])))
    for changed in ({**fovea, "fovea_head": fovea["fovea_torso"]}, {**fovea, "fovea_centre": -fovea["fovea_centre"]}):
        assert not np.allclose(call(net, x, changed)["offset"], out["offset"])
    graphdef, state = nnx.split(net)
    fused = nnx.merge(graphdef, state)
    fused.fuse_for_inference()
    np.testing.assert_allclose(call(fused, x, fovea)["offset"], out["offset"], atol=1e-5)
