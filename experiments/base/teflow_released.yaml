# The authors' released TeFlow code (OpenSceneFlow at commit 848bf86) where it departs from the
# paper's equations (docs/references.md; the differences: docs/supervisors.md). Extend it after
# base/teflow_deltaflow.yaml to train with the released recipe instead of the paper-literal default:
#   extends: [base/pipeline.yaml, base/teflow_deltaflow.yaml, base/teflow_released.yaml, base/profiles.yaml]
# Each line names the paper line (shared/paper/teflow.tex) it departs from. Which recipe the main
# job uses, and why, is measured in docs/experiments.md.
supervisor:
  options:
    # Eq. rel_weight (tex l. 262): w = γ^m (1 + ‖f‖²), unbounded. Released: γ^m (1 + D̂), D̂ the pool's
    # min-max normalised squared NN distance (the internal candidate: ‖f̂‖, no γ): w in [1, 2).
    weight_formula: reference
    # Eq. external_f (l. 213): matches against the other frame's dynamic points P_{t',d}.
    # Released: against all points of the other frame.
    external_targets: all
    # Eq. full_pool (l. 213, t' ∈ {t−h, …, t−1, t+1}): every frame of the window. Released: t−1 and
    # t+1 only (the model exports only pch1, the dataset labels only pch1), for pool and chamfer.
    pool_frames: adjacent
    chamfer_frames: adjacent
    # Eq. our_dcls (l. 303): squared L2 in the point-level and the cluster-level term. Released:
    # mse_loss (the squared error / 3) + the mean over clusters of the unsquared per-cluster mean L2.
    loss_form: reference
    # l. 215 (Top-K of every cluster). Released: a frame gives no candidate for a cluster of <= K points.
    small_clusters: skip
    # l. 213 ("dynamic points"). Released: another frame's point is dynamic when DUFOMap marked it
    # and HDBSCAN clustered it (seflow_auto > 0), for the matching set and the dynamic chamfer.
    other_frame_labels: dynamic_clustered
    # Eq. voting (l. 273) over whatever the pool holds. Released: a cluster with no external
    # candidate gets no target (the internal candidate alone never supervises).
    require_external: true
