"""Networks (Flax NNX): `registry.build(model_cfg, image_shape, rngs)` picks one by `model.name`.

resnet.py       GroupNorm ResNet from stage_sizes (ResNet18 = [2, 2, 2, 2], width 64)
transformer.py  attention (jax.nn.dot_product_attention), encoder/decoder layers, 2D sinusoidal embedding
heads.py        per-perception-head linear layers and MLPs
det.py          DET: DET-MPH (n heads) and DET-SPH (one head)
resnet_mlp.py   the ResNet18+MLP baseline
weights.py      local .npz backbone weights (model.pretrained_backbone)
registry.py     name -> network, and the init Rngs of a run seed
"""
