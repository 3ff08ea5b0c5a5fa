# A worker: the built-in 31-DOF human model scaled to a stature and a body mass.
# A person can do every skill of Table I; reach and fatigue decide the rest.

human worker {
  body height 1.75 m, mass 75 kg
  tcp left_hand, right_hand    # a task takes the cheaper hand for its chain; a tie, the left
  skills all
  capacity 50                  # the paper's C_human: tires faster than the cobot
  recovery 1
  threshold 0 Nm
  weights { complexity 1, dexterity 1, effort 1 }
  payload 23 kg                # NIOSH lifting equation's load constant (Waters et al. 1993)
}
