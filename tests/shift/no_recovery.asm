# The paper's frame (examples/aluminium_frame.asm) with recovery switched off (r = 0) for both
# agents: eq. (4) then only ever raises V, whatever the rest between tasks, cycles and breaks.

import "panda"     # specs/panda.asm  (declares the robot type `panda`)
import "worker"    # specs/worker.asm (declares the human type `worker`)

pose storage_sp = (-0.20, -0.45, 0.05)   # the storage desk, behind the cobot
pose storage_cj = (-0.15, -0.50, 0.05)
pose storage_lp = (-0.30, -0.30, 0.05)
pose bench      = ( 0.55,  0.00, 0.10)   # where the frame is assembled

part SP "small aluminium profile" { mass 392 g }
part LP "long aluminium profile"  { mass 865 g }
part CJ "corner joint"            { mass 58 g }

agent cobot    : panda  { base (0, 0, 0) recovery 0 }
agent operator : worker { base (1.10, 0, -0.75) yaw 180 deg recovery 0 }   # standing on the floor, facing the cobot

assembly frame {
  feed SP: pickup SP at storage_sp, transport SP for 20 s, place SP at bench
  feed CJ: pickup CJ at storage_cj, transport CJ for 20 s, place CJ at bench
  feed LP: pickup LP at storage_lp, transport LP for 20 s, place LP at bench

  join SP, CJ -> half {
    task align_cj: align CJ with SP at bench
    task screw_cj: tool "allen key" at bench for 30 s
  }
  join half, LP -> frame {
    task align_lp: align LP with CJ at bench
    together {
      task hold_lp:  hold LP at bench for 60 s
      task screw_lp: tool "allen key" at bench for 30 s
    }
  }
}
