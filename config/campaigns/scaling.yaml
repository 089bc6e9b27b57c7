# The scaling of cdpr_campaign: the same six cases (300 s of machine time of the default
# trajectory each, about 8 s of one core) on 1 and on 2 workers, side by side:
#   tools/cdpr_campaign config/campaigns/scaling.yaml -o /tmp/scaling_1 --workers 1
#   tools/cdpr_campaign config/campaigns/scaling.yaml -o /tmp/scaling_2 --workers 2
# Each prints "cases: 6 ran in T s" (first submission to last result) and the scheduler's
# overhead per case; the ratio of the two T is the speed-up.
campaign:
  name: "scaling: six 300 s cases of the default trajectory"
  trajectories: [../trajectories/default.yaml]
  seeds: [1, 2, 3, 4, 5, 6]
  variants: [method]
  layers: 1
  duration_s: 300
  light_barrier_rate: 0
