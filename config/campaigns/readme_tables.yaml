# The README's comparison and ablation tables: one layer of the default trajectory, seeds 1, 2
# and 3, the method and each of its ideas switched off (15 cases, about 25 s of CPU each).
#   tools/cdpr_campaign config/campaigns/readme_tables.yaml -o /tmp/readme_tables
# report.md there: "The method against the published machine" and "Ablations".
campaign:
  name: "README tables: one layer of the default trajectory, seeds 1-3, the ablations"
  trajectories: [../trajectories/default.yaml]
  seeds: [1, 2, 3]
  variants: [method, constant-radius, no-slack-regulation, no-tilt-correction, ideal-cables]
  layers: 1
  duration_s: 0
  light_barrier_rate: 0
