# A UR5 at the hinge of control_box.asm: its joints turn +-2 pi, and its reachability must count
# every frame an IK can reach.

import "worker"

robot ur5 {
  urdf "ur5"
  tcp tool0
  skills pickup, insert, slide, retract, transport, place, drill, hold
  capacity [150, 150, 150, 28, 28, 28]
}

pose hinge = (0.60, -0.42, 0.17)
pose gland = (0.45, -0.22, 0.08)

part DOOR "hinged door" { mass 1.3 kg }

agent ur : ur5 { base (0, -0.85, 0) }

agent fitter : worker {
  base (1.10, -0.42, -0.75) yaw 180 deg
  body height 1.68 m, mass 62 kg
}

assembly done {
  feed DOOR: pickup DOOR at gland, transport DOOR, place DOOR at hinge

  join DOOR -> done {
    task hold_door: hold DOOR at hinge for 45 s
  }
}
