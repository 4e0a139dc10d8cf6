"""The paper's flat end-to-end baselines as agents of the benchmark and the envs they train on: what each one
observes (`specs`), NoMap and OracleMap (Occ) / (Occ+Obj) (`flat`) and OracleMap-Waypoints (`waypoints`)."""
