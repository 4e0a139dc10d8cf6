"""HTP's learned modules and the paper's learned baselines.

* `networks` -- the torch modules (perception CNNs, the auto-encoder, the GCN, the SB3 policies that act);
* `training` -- `mjhot train NAME`: one base (`training.base.Trainer`) and a trainer per trainable module,
  listed in one registry (`training.registry`);
* `baselines` -- the flat end-to-end baselines as agents of the benchmark, and the envs they train on;
* `collect` and `frames` -- `mjhot collect`'s frames with perception labels, which the perception trainers read;
* `store` -- the shipped checkpoints (`checkpoints/`), loaded by name; `infer` -- a network on the robot's
  frames (what HTP's modules call); `cards` -- what the model cards under docs/models/ share;
* `safe` -- how every file here is read without running code from it (torch files as plain data with a digest
  of their content, numpy archives without pickles): what nothing may bypass.
"""
