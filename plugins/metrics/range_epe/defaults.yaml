# metric/range_epe — defaults (RangeEpeOptions is the source of truth).
edges: [0.0, 35.0, 50.0, 75.0, 100.0]   # lower edges of the 3-D distance ranges (m); the last is open
speed_threshold: 1.4                    # m/s; dynamic when |gt - pose flow| * frame_rate >= this
frame_rate: 10.0                        # Hz
