# Mounting a servo motor on a gearbox: two Panda cobots and one worker.
# The 6 kg motor has to be held against the gearbox flange for the 90 s it takes to torque
# its four bolts. That is too long for a person holding it out at the flange, and more than one
# Panda can carry (3 kg payload), so the plan can have both cobots share it (`load` on each
# hold) or have one agent take the whole weight; a heavy, long hold is what the effort term
# of eq. (7) is for.
#
# World frame: origin at the base of the first cobot on the bench top (0.75 m above the floor),
# x towards the worker, z up. The second cobot stands 0.80 m to the first one's left (+y). The
# gearbox is clamped on the bench between them (its body from x 0.30 to 0.55, centred on
# y 0.40) with its input flange at x 0.55 facing the worker, so every pose of the joint is
# 0.5-0.85 m from both cobot bases, within a Panda's reach. The worker stands on the floor in
# front of the bench, facing the cobots, and reaches the bench from x 0.4 to 0.7.

import "panda"
import "worker"

# Storage behind the cobots (each reaches its own shelf, about 0.45 m behind its base).
pose shelf_cp = (-0.25, -0.35, 0.05)   # couplings, behind the first cobot
pose shelf_br = (-0.25,  1.15, 0.05)   # brackets, behind the second cobot
# The motor arrives on a cart at the worker's right, level with the bench top.
pose cart     = ( 0.85,  0.80, 0.00)
pose staging  = ( 0.70,  0.62, 0.05)   # beside the gearbox, where the motor is put down
pose tray     = ( 0.25,  0.40, 0.02)   # kitting tray between the two cobots

# The joint. The gearbox input shaft stands 2 cm out of the flange, 0.25 m above the bench;
# the motor's body reaches 0.15 m out from the flange towards the worker, and is gripped on
# each flank at its centre of mass.
pose shaft   = (0.57, 0.40, 0.25)
pose flange  = (0.55, 0.40, 0.25)   # the bolt circle, where the wrench works
pose grip_l  = (0.62, 0.30, 0.25)   # the motor's right flank, held by the first cobot
pose grip_r  = (0.62, 0.50, 0.25)   # its left flank, held by the second cobot
pose plug    = (0.66, 0.40, 0.36)   # terminal box on top of the motor
pose bracket = (0.48, 0.60, 0.10)   # torque support on the gearbox's side

part GB "gearbox, clamped on the bench" { mass 9.5 kg }
part CP "shaft coupling"                { mass 350 g }
part MT "servo motor, 1.5 kW"           { mass 6.0 kg }
part BR "torque support bracket"        { mass 800 g }

agent cobot_a  : panda  { base (0, 0, 0) }
agent cobot_b  : panda  { base (0, 0.80, 0) }
agent operator : worker { base (1.10, 0.40, -0.75) yaw 180 deg }   # in front of the gearbox

assembly drive {
  # GB has no feed: it is already clamped in place.
  feed CP: pickup CP at shelf_cp, transport CP, place CP at tray
  feed MT: pickup MT at cart, transport MT for 12 s, place MT at staging
  feed BR: pickup BR at shelf_br, transport BR, place BR at tray

  join GB, CP -> input {
    task fit_cp: insert CP into GB at shaft for 12 s force 25 N
  }

  # Two ways to put the motor on: the cobots share its weight while the worker torques the
  # bolts, or one agent holds all of it.
  join input, MT -> motor_on {
    task align_mt: align MT with GB at flange for 20 s
    together {
      task hold_mt_a: hold MT at grip_l for 90 s load 3.0 kg
      task hold_mt_b: hold MT at grip_r for 90 s load 3.0 kg
      task bolt_mt:   tool "torque wrench" at flange for 90 s
    }
  }
  join input, MT -> motor_on {
    task align_solo: align MT with GB at flange for 20 s
    together {
      task hold_solo: hold MT at flange for 90 s
      task bolt_solo: tool "torque wrench" at flange for 90 s
    }
  }

  # The bracket and the motor cable need no order between them.
  join motor_on, BR -> drive {
    parallel {
      task fit_br:  slide BR onto GB at bracket for 15 s force 20 N
      task plug_mt: insert "motor cable plug" into MT at plug for 8 s force 15 N
    }
    task fix_br: tool "hex key" at bracket for 40 s
  }
}

settings {
  fatigue accumulated   # the 90 s hold tires whoever did the alignment before it
}
