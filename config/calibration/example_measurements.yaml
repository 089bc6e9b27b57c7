# Theodolite measurements of the machine, input of `rosrun cdpr_printer calibrate`.
# All lengths in metres. Every position is in the THEODOLITE'S OWN FRAME: the instrument
# levelled, origin at its centre (where its axes cross), z up along its vertical axis, x along
# the zero of its horizontal circle, y 90 deg counter-clockwise from x seen from above
# (right-handed; a horizontal circle reading Hz clockwise is at azimuth -Hz from x). Where the
# theodolite stands and how it is turned does not matter: calibrate finds both.
#
# description: free text (who, when, which instrument); optional, copied into the output.
# theodolite:
#   height: height of the instrument centre above the floor (m, the tape measure's reading).
#           The floor is z = 0 of the world.
# cables: one entry per cable of the template geometry, by its name (cable1 ... cable4):
#   winch:  the markers on that cable's winch drum frame, two (or more) by name, each
#           {position: [x, y, z] as measured, offset: [dx, dy, dz]}; offset = the vector from
#           the marker to A0 (the middle of the drum, closest to the wall) in the winch's own
#           frame (z up, any heading: from its drawing). The markers must be at least 5 cm
#           apart horizontally so that the winch's heading can be found.
#   pulley: the same for the pulley frame; offset = from the marker to A (the point of the
#           pulley's swivel axis at the height of the wheel's axis).
# walls: WEST, EAST, NORTH (the usable walls; WEST defines the world's y axis): two (or more)
#           vertical marks on each (a plumb line or a vertical strip on the wall, at least 1 m
#           apart along the wall), each by name a list of points [x, y, z] sighted on the
#           mark at two (or more) heights at least 0.5 m apart. The lean of each mark checks
#           that the wall is vertical.
#
# This example was generated from the reference geometry (its positions rounded to
# 0.1 mm like an instrument export):
#   /usr/bin/python3 -c 'import sys; sys.path.insert(0, "python"); from cdpr_tools import
#   calibration as c; print(c.example_text(c.read_template(sys.argv[1])[0]), end="")'
#   config/geometry/reference.yaml > config/calibration/example_measurements.yaml
description: 'example: the reference machine (config/geometry/reference.yaml) seen by a total station at x 0.35, y 0.20 m, turned by 123.4 deg, with 1 mm on the distance and 5 arc seconds on each angle'
theodolite:
  height: 1.4520          # m above the floor
cables:
  cable1:
    winch:   # offsets: marker -> A0, in the winch's frame
      W1: {position: [3.9151, 0.8340, -0.9319], offset: [-0.1500, 0.0000, -0.1200]}
      W2: {position: [3.6212, 0.7738, -0.9318], offset: [0.1500, 0.0000, -0.1200]}
    pulley:  # offsets: marker -> A, in the pulley's frame
      P1: {position: [3.6635, 0.8892, 2.8468], offset: [-0.1200, -0.0600, -0.1000]}
      P2: {position: [3.7628, 0.6698, 2.8482], offset: [0.1200, -0.0600, -0.1000]}
  cable2:
    winch:   # offsets: marker -> A0, in the winch's frame
      W1: {position: [1.1442, -3.0524, -0.9324], offset: [-0.1500, 0.0000, -0.1200]}
      W2: {position: [1.0967, -3.3479, -0.9320], offset: [0.1500, 0.0000, -0.1200]}
    pulley:  # offsets: marker -> A, in the pulley's frame
      P1: {position: [1.2487, -3.2405, 2.8490], offset: [-0.1200, -0.0600, -0.1000]}
      P2: {position: [1.0752, -3.0726, 2.8476], offset: [0.1200, -0.0600, -0.1000]}
  cable3:
    winch:   # offsets: marker -> A0, in the winch's frame
      W1: {position: [-3.3312, -0.2265, -0.9323], offset: [-0.1500, 0.0000, -0.1200]}
      W2: {position: [-3.6036, -0.1032, -0.9319], offset: [0.1500, 0.0000, -0.1200]}
    pulley:  # offsets: marker -> A, in the pulley's frame
      P1: {position: [-3.5679, -0.2534, 2.8482], offset: [-0.1200, -0.0600, -0.1000]}
      P2: {position: [-3.3354, -0.1924, 2.8477], offset: [0.1200, -0.0600, -0.1000]}
  cable4:
    winch:   # offsets: marker -> A0, in the winch's frame
      W1: {position: [-0.9565, 3.8978, -0.9321], offset: [-0.1500, 0.0000, -0.1200]}
      W2: {position: [-0.6806, 3.7793, -0.9319], offset: [0.1500, 0.0000, -0.1200]}
    pulley:  # offsets: marker -> A, in the pulley's frame
      P1: {position: [-0.8977, 3.9461, 2.8477], offset: [-0.1200, -0.0600, -0.1000]}
      P2: {position: [-0.8577, 3.7100, 2.8481], offset: [0.1200, -0.0600, -0.1000]}
walls:
  WEST:
    W1: [[-0.3798, 3.7838, -0.9521], [-0.3798, 3.7844, 1.0481]]   # low, high
    W2: [[3.2926, 1.3614, -0.9517], [3.2935, 1.3620, 1.0477]]   # low, high
  EAST:
    E1: [[0.4085, -2.9993, -0.9525], [0.4081, -2.9972, 1.0479]]   # low, high
    E2: [[-3.2560, -0.5624, -0.9517], [-3.2562, -0.5623, 1.0479]]   # low, high
  NORTH:
    N1: [[3.8668, 0.5089, -0.9520], [3.8673, 0.5089, 1.0481]]   # low, high
    N2: [[1.4489, -3.1689, -0.9526], [1.4479, -3.1667, 1.0479]]   # low, high
