"""Package data: the URDFs and their package.xml (see resarm_drake.resources)."""
