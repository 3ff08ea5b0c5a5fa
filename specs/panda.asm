# The Franka Emika Panda cobot with its standard gripper, as in the paper's experiment.
# It has no perception and no screwing tool, so `align` and `tool` are not among its skills
# (the paper's Table II); every other skill of Table I is.

robot panda {
  urdf "panda"                 # robots/panda.urdf
  tcp panda_hand_tcp           # between the fingers
  skills pickup, insert, slide, retract, transport, place, drill, hold
  capacity 100                 # the paper's C_cobot, the same for every joint
  recovery 1
  threshold 0 Nm
  weights { complexity 1, dexterity 1, effort 1 }
  payload 3 kg                 # Franka Emika Panda datasheet: 3 kg payload
}
