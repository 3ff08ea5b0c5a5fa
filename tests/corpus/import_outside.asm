
# an import that leaves the spec's folder (and is not a shipped spec or an --include)
# expect: 5:8: cannot import '../../examples/aluminium_frame': examples/aluminium_frame.asm is outside the folders this spec may import from
# hint: a spec imports from its own folder and below, the shipped specs and the folders given with --include (tests/corpus, specs)
import "../../examples/aluminium_frame"
import "lib/cell"

part A { mass 1 kg }
assembly X {
  join A -> X { task t: hold A at bench }
}
