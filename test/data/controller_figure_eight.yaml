# A short figure-eight for the controller's rostests: 6.2 m, one self-intersection at
# (0, 0.7), smallest radius of curvature 0.29 m, starting 0.85 m west of the
# simulator's start pose. The periodic cubic spline through the points of
# (1.2 sin t, 0.7 + 0.4 sin 2t) at 32 equally spaced t from -pi/4. Load it with
# min_self_intersections <= 1.
trajectory:
  name: "figure eight (test)"
  points:
    - [-0.8485,  0.3000]
    - [-0.6667,  0.3304]
    - [-0.4592,  0.4172]
    - [-0.2341,  0.5469]
    - [ 0.0000,  0.7000]
    - [ 0.2341,  0.8531]
    - [ 0.4592,  0.9828]
    - [ 0.6667,  1.0696]
    - [ 0.8485,  1.1000]
    - [ 0.9978,  1.0696]
    - [ 1.1087,  0.9828]
    - [ 1.1769,  0.8531]
    - [ 1.2000,  0.7000]
    - [ 1.1769,  0.5469]
    - [ 1.1087,  0.4172]
    - [ 0.9978,  0.3304]
    - [ 0.8485,  0.3000]
    - [ 0.6667,  0.3304]
    - [ 0.4592,  0.4172]
    - [ 0.2341,  0.5469]
    - [ 0.0000,  0.7000]
    - [-0.2341,  0.8531]
    - [-0.4592,  0.9828]
    - [-0.6667,  1.0696]
    - [-0.8485,  1.1000]
    - [-0.9978,  1.0696]
    - [-1.1087,  0.9828]
    - [-1.1769,  0.8531]
    - [-1.2000,  0.7000]
    - [-1.1769,  0.5469]
    - [-1.1087,  0.4172]
    - [-0.9978,  0.3304]
  speed: 0.03
  layers: 1
  first_layer_height: 1.00
  layer_rise: 0.0
