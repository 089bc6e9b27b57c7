# A small circle for the controller's rostests: radius 0.6 m around (0, 0.9), 3.8 m long,
# starting at the simulator's start pose (0, 0.3) and turning counter-clockwise, so that
# printing begins about a second after the pose is confirmed. It does not cross itself:
# load it with min_self_intersections 0.
trajectory:
  name: "circle (test)"
  points:
    - [ 0.0000,  0.3000]
    - [ 0.1553,  0.3204]
    - [ 0.3000,  0.3804]
    - [ 0.4243,  0.4757]
    - [ 0.5196,  0.6000]
    - [ 0.5796,  0.7447]
    - [ 0.6000,  0.9000]
    - [ 0.5796,  1.0553]
    - [ 0.5196,  1.2000]
    - [ 0.4243,  1.3243]
    - [ 0.3000,  1.4196]
    - [ 0.1553,  1.4796]
    - [ 0.0000,  1.5000]
    - [-0.1553,  1.4796]
    - [-0.3000,  1.4196]
    - [-0.4243,  1.3243]
    - [-0.5196,  1.2000]
    - [-0.5796,  1.0553]
    - [-0.6000,  0.9000]
    - [-0.5796,  0.7447]
    - [-0.5196,  0.6000]
    - [-0.4243,  0.4757]
    - [-0.3000,  0.3804]
    - [-0.1553,  0.3204]
  speed: 0.03
  layers: 1
  first_layer_height: 1.00
  layer_rise: 0.0
