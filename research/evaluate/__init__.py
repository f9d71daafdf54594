"""Closed-loop evaluation (paper Sec. III): trials on the simulated humanoid, SR and CE.

runner      evaluate(config, run_dir | estimator factory, out_dir): the job, over worker processes
trial       trial identity (screw, seed), the bit per screw, the outcome row and the rule that judges it
estimators  the estimator interface (an Estimate: offset, and a network's per-head outputs): oracle, network
plant       one randomised CPU MuJoCo world seen through encoders and cameras, and its servo
lockstep    many trials stepped together, one batched estimator call per 10 Hz tick
engagement  the capture region: does the spinning blade engage the slot when pushed down
stats       Wilson intervals, Fisher and McNemar tests, per (model, screw) summaries, Table II as CSV/Markdown
media       a GIF of a few trials (head | torso | side view)
conditions  evaluation-time conditions (lights, camera mounts, calibration, encoders, clutter, occluder,
            screw size, start distance): named levels of config overrides and world transforms
robustness  the suite: every model under each condition's levels beside the nominal, its report
"""
