# The plugins the teflow tools use when neither the command line nor an experiment names them
# (teflow/run/tool_defaults.hpp): the engine itself names no plugin. Edit to change every tool's
# default; an experiment's own sections always win.
eval:
  metrics:                # teflow eval, teflow predict, and an experiment without eval.metrics:
    - name: threeway_epe  # what OpenSceneFlow's eval.py prints
    - name: bucketed_epe
    - name: range_epe
labels:
  chain:                  # teflow supervise on a scene without dufo labels and without --experiment
    - name: dufomap       # their defaults are the reference's label settings
    - name: hdbscan
