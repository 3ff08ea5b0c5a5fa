# The compile benchmark of reachability maps (bench/bench_maps.py): 10 poses, 3 agents (a Panda,
# a UR5 and a worker). The poses lie off the 5 cm grid, so every D read from a map is
# interpolated, never a voxel centre. World frame as in examples/control_box.asm: the Panda's
# base on the bench top, the UR5 0.85 m to its right, the worker facing them.

import "panda"
import "worker"

robot ur5 {
  urdf "ur5"
  tcp tool0
  skills pickup, insert, slide, retract, transport, place, drill, hold
  capacity [150, 150, 150, 28, 28, 28]
  recovery 1
  threshold 0 Nm
  payload 5 kg
}

pose store_a = (-0.28, -0.13, 0.04)
pose store_b = (-0.27,  0.26, 0.06)
pose store_c = ( 0.17, -0.41, 0.03)
pose store_d = ( 0.62, -0.07, 0.03)
pose store_e = ( 0.83, -0.61, 0.01)
pose site_a  = ( 0.44, -0.41, 0.03)
pose site_b  = ( 0.46, -0.43, 0.07)
pose site_c  = ( 0.43, -0.23, 0.09)
pose site_d  = ( 0.58, -0.44, 0.16)
pose site_e  = ( 0.52, -0.31, 0.12)

part A { mass 400 g }
part B { mass 150 g }
part C { mass 600 g }
part D { mass 120 g }
part E { mass 900 g }

agent arm    : panda  { base (0, 0, 0) }
agent ur     : ur5    { base (0, -0.85, 0) }
agent fitter : worker { base (1.10, -0.42, -0.75) yaw 180 deg }

assembly box {
  feed A: pickup A at store_a, transport A for 10 s, place A at site_a
  feed B: pickup B at store_b, transport B for 10 s, place B at site_b
  feed C: pickup C at store_c, transport C for 10 s, place C at site_c
  feed D: pickup D at store_d, transport D for 10 s, place D at site_d
  feed E: pickup E at store_e, transport E for 10 s, place E at site_e
  join A, B -> AB { task hold_b: hold B at site_b for 20 s }
  join AB, C -> ABC { task hold_c: hold C at site_c for 20 s }
  join ABC, D -> ABCD { task hold_d: hold D at site_d for 20 s }
  join ABCD, E -> box { task hold_e: hold E at site_e for 20 s }
}
