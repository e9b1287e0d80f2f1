# The paper's loop architecture replayed. scripts/study runs it twice, after the main study:
#  - results/study/paper-loop/: with the periods this machine measured in the main study
#    (`--loop-periods-from results/study/summary.json`: ours registration + AC evaluation, Rydén cloud
#    preparation + uncapped AC evaluation);
#  - results/study/paper-loop-paper-periods/: with the paper's Table I periods below, as a labelled variant.
#
# The default study (config/study.yaml) runs the constraint at 1 kHz, decoupled from the camera, with
# one hand speed for both methods. The paper ran Algorithm 1 as one sequential loop per method: each
# iteration registers the newest cloud, evaluates the AC, enforces and commands one step, and lasts
# the registration plus the AC evaluation (Table I: 43.48 Hz ours, 35.71 Hz Rydén). The run time then
# follows the loop rate. This file replays that; every key not listed takes the default of
# config/study.yaml (same seeds, phantom, camera, controller).
runs_per_level: 4                    # the paper's 4 runs per level (the replay answers one question: run time vs loop rate)
scenarios:                           # static: 1 trial, as in the paper
  static: {runs: 1}
  dynamic-slow: {}
  dynamic-fast: {}
  dynamic-mixed: {}
loop:
  paper_faithful_single_loop: true   # one loop per method at the periods below, one step per iteration
  world_dt_s: 0.0001                 # [s] world step: fine enough that a measured period (~1-2 ms here) spans whole steps within 5 %
  single_loop_period_ours_s: 0.023   # [s] registration 16 ms + AC evaluation 7 ms [paper Table I]
  single_loop_period_ryden_s: 0.028  # [s] AC evaluation 28 ms [paper Table I]
surgeon:
  stride_max_m: 0.001        # [m] free step per iteration: 1 mm, equal to the constrained step below, so the
                             # hand speed is step x loop rate (43.5 / 35.7 mm/s with the paper's periods), at most
                             # the arm's 50 mm/s
  constrained_step: unit-mm  # Algorithm 1's constrained step Δx_AC / ||Δx_AC||, a unit vector (mm, the
                             # controller's units) [paper, literal reading]
