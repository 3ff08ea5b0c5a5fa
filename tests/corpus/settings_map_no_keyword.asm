
# a file name with no `map` before it
# expect: 12:11: a file name here needs `map` before it
# hint: settings { map "panda.zarr" }
import "lib/cell"

part A { mass 1 kg }
assembly X {
  join A -> X { task t: hold A at bench }
}
settings {
  seed 7, "panda.zarr"
}
