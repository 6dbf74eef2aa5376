"""Running a model: the assembly of its mechanical tree, the step and the guards, the
Exudyn adapter (:mod:`.exudyn`, the only place that imports Exudyn), the contact-model
hand-over, the result cache, :func:`simulate` and the :class:`Result` it returns."""
