# The default printed curve: a closed loop of about 27.7 m over the reference room's floor,
# crossing itself 9 times (at least two crossings is the artist's constraint), smallest
# radius of curvature 0.86 m. The curve is the periodic cubic spline through these points,
# parameterised by cumulative chord length. Generated from the epitrochoid
# (0.5 cos t + 1.1 cos 4t, 0.2 + 0.5 sin t + 1.1 sin 4t) at 48 equally spaced t.
trajectory:
  name: "epitrochoid 4:1"
  points:
    - [ 1.6000,  0.2000]
    - [ 1.4484,  0.8153]
    - [ 1.0330,  1.2820]
    - [ 0.4619,  1.4913]
    - [-0.1170,  1.4026]
    - [-0.5560,  1.0544]
    - [-0.7464,  0.5536]
    - [-0.6482,  0.0467]
    - [-0.3000, -0.3196]
    - [ 0.1913, -0.4381]
    - [ 0.6794, -0.2697]
    - [ 1.0179,  0.1457]
    - [ 1.1000,  0.7000]
    - [ 0.8874,  1.2457]
    - [ 0.4206,  1.6356]
    - [-0.1913,  1.7619]
    - [-0.8000,  1.5856]
    - [-1.2570,  1.1467]
    - [-1.4536,  0.5536]
    - [-1.3493, -0.0456]
    - [-0.9830, -0.5026]
    - [-0.4619, -0.7087]
    - [ 0.0670, -0.6232]
    - [ 0.4569, -0.2847]
    - [ 0.6000,  0.2000]
    - [ 0.4569,  0.6847]
    - [ 0.0670,  1.0232]
    - [-0.4619,  1.1087]
    - [-0.9830,  0.9026]
    - [-1.3493,  0.4456]
    - [-1.4536, -0.1536]
    - [-1.2570, -0.7467]
    - [-0.8000, -1.1856]
    - [-0.1913, -1.3619]
    - [ 0.4206, -1.2356]
    - [ 0.8874, -0.8457]
    - [ 1.1000, -0.3000]
    - [ 1.0179,  0.2543]
    - [ 0.6794,  0.6697]
    - [ 0.1913,  0.8381]
    - [-0.3000,  0.7196]
    - [-0.6482,  0.3533]
    - [-0.7464, -0.1536]
    - [-0.5560, -0.6544]
    - [-0.1170, -1.0026]
    - [ 0.4619, -1.0913]
    - [ 1.0330, -0.8820]
    - [ 1.4484, -0.4153]
  speed: 0.03               # m/s along the curve
  layers: 146
  first_layer_height: 1.00  # m, nominal height of B on layer 1
  layer_rise: 0.0           # m per layer: B follows the structure through the fictive height
