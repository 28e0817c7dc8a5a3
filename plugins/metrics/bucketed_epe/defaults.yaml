# metric/bucketed_epe — defaults (BucketedEpeOptions is the source of truth).
range_shape: radius   # choices: radius (OpenSceneFlow: |xy|_2 <= max_range), box (official: |xy|_inf < max_range), none
max_range: 35.0       # metres
per_bucket: false     # true: the table also lists every non-empty dynamic bucket (points, speed, error, ratio)
