# segmenter/teacher_flow — defaults (TeacherFlowOptions is the source of truth).
solver: {name: icpflow, options: {}}   # the teacher: any solver plugin with its options
key: teacher                           # label key of the stored flow (supervisor/pseudo_labels' key)
seed: 42069                            # frame t is solved with torch seeded seed + t
