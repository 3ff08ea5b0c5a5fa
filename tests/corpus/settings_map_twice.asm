
# a map given twice
# expect: 12:21: map 'panda.zarr' is given twice
# note: 12:7: first given here
import "lib/cell"

part A { mass 1 kg }
assembly X {
  join A -> X { task t: hold A at bench }
}
settings {
  map "panda.zarr", "panda.zarr"
}
