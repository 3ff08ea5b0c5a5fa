# Fitting out a small control box: a Panda, a UR5 and one worker.
# A DIN rail is kitted with a power supply and a relay module (in either order), screwed into a
# sheet-steel enclosure while a cable-gland hole is drilled, and the door is hung on its hinge.
# The enclosure can come from two places (two feeds of one part), and the rail kit can be built
# in two orders (two joins that make `rail_kit`).
#
# World frame: origin at the Panda's base on the bench top (0.75 m above the floor), x towards
# the worker, z up. The UR5 stands on the bench 0.85 m to the Panda's right (-y). The enclosure
# is clamped between them on its back, opening up: it spans x 0.30-0.60 and y -0.62 to -0.22,
# 0.17 m deep. Every pose on it is 0.5-0.8 m from both robot bases. The worker stands on the
# floor in front of the enclosure, facing the robots, and reaches the bench from x 0.4 to 0.7.

import "panda"
import "worker"

# A UR5 with a parallel gripper on its flange. Its joint torque limits (150 Nm for the three
# big joints, 28 Nm for the wrist) set its endurance, joint by joint: capacity C_i = rated torque
# x 1 s, so a joint holding its rated torque reaches V = 0.63 in a second (docs/language.md,
# Choosing capacity).
robot ur5 {
  urdf "ur5"   # robots/ur5.urdf
  tcp tool0
  skills pickup, insert, slide, retract, transport, place, drill, hold
  capacity [150, 150, 150, 28, 28, 28]
  recovery 1
  threshold 0 Nm
  payload 5 kg   # Universal Robots UR5 technical specifications: 5 kg payload
}

# Stores. The shelves behind the Panda and the pallet behind the UR5 are out of the worker's
# reach; the trolley and the door rack beside the worker are at the far edge of the robots'
# reach.
pose shelf_rail = (-0.30, -0.15, 0.05)
pose shelf_psu  = (-0.30,  0.25, 0.05)
pose shelf_rly  = (-0.25,  0.45, 0.05)
pose pallet     = (-0.30, -1.10, 0.00)   # enclosures, behind the UR5
pose trolley    = ( 0.85, -0.85, 0.00)   # enclosures, at the worker's left
pose rack       = ( 0.85,  0.05, 0.05)   # doors, at the worker's right
pose door_rest  = ( 0.70, -0.05, 0.02)   # where a door is laid down before it is hung
pose kit        = ( 0.15, -0.42, 0.02)   # rail kitting jig between the robots

# On the enclosure.
pose fixture   = (0.45, -0.42, 0.02)     # the enclosure's clamp
pose rail_slot = (0.45, -0.42, 0.06)     # the rail's place on the back plate
pose gland     = (0.45, -0.22, 0.08)     # cable-gland hole in the side wall facing the Panda
pose hinge     = (0.60, -0.42, 0.17)     # hinge edge, on the worker's side of the opening

part BOX  "sheet-steel enclosure" { mass 3.4 kg }
part RAIL "DIN rail, 35 mm"       { mass 150 g }
part PSU  "24 V power supply"     { mass 620 g }
part RLY  "relay module"          { mass 120 g }
part DOOR "hinged door"           { mass 1.3 kg }

agent arm : panda { base (0, 0, 0) }
agent ur  : ur5   { base (0, -0.85, 0) }

agent fitter : worker {
  base (1.10, -0.42, -0.75) yaw 180 deg   # standing on the floor, facing the robots
  body height 1.68 m, mass 62 kg
  weights { complexity 1, dexterity 1, effort 2 }   # ergonomics first: effort counts double
}

assembly cabinet {
  feed BOX:  pickup BOX at pallet, transport BOX for 15 s, place BOX at fixture
  feed BOX:  pickup BOX at trolley, transport BOX for 8 s, place BOX at fixture
  feed RAIL: pickup RAIL at shelf_rail, transport RAIL, place RAIL at kit
  feed PSU:  pickup PSU at shelf_psu, transport PSU, place PSU at kit
  feed RLY:  pickup RLY at shelf_rly, transport RLY, place RLY at kit
  feed DOOR: pickup DOOR at rack, transport DOOR, place DOOR at door_rest

  # The rail kit, power supply first or relay first.
  join RAIL, PSU -> rail_psu {
    task snap_psu: slide PSU onto RAIL at kit for 6 s force 30 N
  }
  join rail_psu, RLY -> rail_kit {
    task snap_rly: slide RLY onto RAIL at kit for 6 s force 20 N
  }
  join RAIL, RLY -> rail_rly {
    task snap_rly_first: slide RLY onto RAIL at kit for 6 s force 20 N
  }
  join rail_rly, PSU -> rail_kit {
    task snap_psu_last: slide PSU onto RAIL at kit for 6 s force 30 N
  }

  # The kit goes in whole (890 g); then the rail is screwed down while the gland hole is drilled.
  join BOX, rail_kit -> fitted {
    task insert_rail: insert RAIL into BOX at rail_slot for 10 s load 890 g
    parallel {
      task screw_rail:  tool "screwdriver" at rail_slot for 40 s
      task drill_gland: drill BOX at gland for 25 s force 40 N
    }
  }

  # Someone keeps the door on its hinge while the worker drives the pin in.
  join fitted, DOOR -> cabinet {
    task align_door: align DOOR with BOX at hinge
    together {
      task hold_door: hold DOOR at hinge for 45 s
      task pin_hinge: tool "hinge pin and mallet" at hinge for 20 s
    }
  }
}

settings {
  objective makespan, cost   # a rush order: the shortest plan first, then the cheapest of those
}
