"""The one canonical trainer: `trainer.train(config, dataset_path) -> run_dir`, `predictor.Predictor.load(run_dir)`.

optimizer.py    AdamW with clipping, warm-up and schedule
step.py         jitted train/eval steps, data-parallel over a 1-D device mesh
metrics.py      per-epoch metrics (keys of metrics.jsonl)
checkpoints.py  orbax latest/best checkpoints
trainer.py      the epoch loop, resume, NaN stop
predictor.py    a trained run as a callable estimator (metres)
"""
