"""The plug-ins: absorber morphologies (:mod:`.morphologies`) and rotor types (:mod:`.rotors`)
behind their base interfaces. Each is one module; the model file's registry
(:mod:`cpva_mbs.modelfile.registry`) names them."""
