# Ablation of "ours": what each of our additions to the paper's method buys.
#
# scripts/study runs it into results/study/ablation/ (one study per variant, ours only, the dynamic
# scenarios): `frdac experiment --config config/study-ablation.yaml --out DIR`. Every key outside
# `ablation:` is a normal study config (defaults: config/study.yaml); each variant's `set:` overrides
# it key by key. The report's "Ablation" section compares the variants on true-surface safety,
# tracking metrics and run time.
methods: [ours]
runs_per_level: 4
scenarios:
  dynamic-slow: {}
  dynamic-fast: {}
  dynamic-mixed: {}

ablation:
  - name: paper
    description: "ours as in the paper: engage at d_safe (no error bound, no margin), no motion prediction, no supervisor, the robust solver's
      answer on every frame (no dense refinement); the TEASER++-style similarity with scale, which the paper
      calls its affine registration"
    set:
      ours: {error_bound: false, engage_margin_m: 0, predict_motion: false}
      loop: {supervisor: false}
      registration: {dense_refinement: false, affine_refinement: false}
  - name: paper-plus-margin
    description: "the paper's method + the 6.5 mm engagement margin"
    set:
      ours: {error_bound: false, engage_margin_m: 0.0065, predict_motion: false}
      loop: {supervisor: false}
      registration: {dense_refinement: false, affine_refinement: false}
  - name: paper-plus-prediction
    description: "the paper's method + motion prediction (latency compensation)"
    set:
      ours: {error_bound: false, engage_margin_m: 0, predict_motion: true}
      loop: {supervisor: false}
      registration: {dense_refinement: false, affine_refinement: false}
  - name: paper-plus-supervisor
    description: "the paper's method + the safety supervisor"
    set:
      ours: {error_bound: false, engage_margin_m: 0, predict_motion: false}
      loop: {supervisor: true}
      registration: {dense_refinement: false, affine_refinement: false}
  - name: paper-plus-dense-refinement
    description: "the paper's method + dense similarity ICP after each frame's robust solve"
    set:
      ours: {error_bound: false, engage_margin_m: 0, predict_motion: false}
      loop: {supervisor: false}
      registration: {dense_refinement: true, affine_refinement: false}
  - name: paper-plus-error-bound
    description: "the paper's method + the online error bound m(t) (engage at d_safe + m(t))"
    set:
      ours: {error_bound: true, predict_motion: false}
      loop: {supervisor: false}
      registration: {dense_refinement: false, affine_refinement: false}
  - name: all-fixed-margin
    description: "all our additions, with the fixed 6.5 mm margin instead of the error bound"
    set:
      ours: {error_bound: false, engage_margin_m: 0.0065}
  - name: all
    description: "all our additions together (the default 'ours' of config/study.yaml: the error bound)"
    set: {}
