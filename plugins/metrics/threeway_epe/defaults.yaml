# metric/threeway_epe — defaults (ThreewayEpeOptions is the source of truth).
averaging: per_frame      # choices: per_frame (OpenSceneFlow local), whole_set (official leaderboard)
max_radius: 35.0          # keep points with |xy| <= this (m); 0 keeps all (official: Close + Far)
dynamic_threshold: 0.05   # |flow - pose flow| >= this is dynamic (m/frame)
