"""The scissor designer tab: the form (:mod:`~mera.app.designer.form`), the cached computations
(:mod:`~mera.app.designer.compute`), the layout (:mod:`~mera.app.designer.layout`), the figures
(:mod:`~mera.app.designer.figures`) and the callbacks (:mod:`~mera.app.designer.callbacks`)."""
