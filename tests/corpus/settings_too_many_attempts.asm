
# samples and step each allowed, together too much work per index
# expect: 12:17: samples 5,000 with a step of 3 deg make 600,000 IK attempts per reachability index; at most 60,000
# hint: fewer samples or a larger step (each index would take minutes and gigabytes)
import "lib/cell"

part A { mass 1 kg }
assembly X {
  join A -> X { task t: hold A at bench }
}
settings {
  samples 5000, step 3 deg
}
