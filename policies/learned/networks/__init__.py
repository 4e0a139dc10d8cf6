"""The learned modules' networks (torch): HTP's perception CNNs and auto-encoder (`perception`), the GCN
exploration scorer (`gcn`), the SB3 policies that act (`actors`: object navigation, the flat baselines) and the
flat baselines' encoder (`flat`). The checkpoints of `policies.learned.store` rebuild them by name."""
