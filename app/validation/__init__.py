"""Physics validation: cases with known answers, and the stability matrix.

Each case module (dam_break, drop_oscillation, laplace_pressure, hydrostatic, momentum,
cube_to_sphere) offers:
    LEVELS               resolution parameters, coarsest first (>= 3)
    scene(level, variant) -> scene dict for sim.PhysicsConfig.from_scene / sim.build
    run(level, variant)   -> one result row (see common.row)
and pure-numpy analysis functions, unit-tested on synthetic data. `stability` holds the matrix
of stiff and extreme set-ups; `report` writes the markdown table and the plots.
"""

CASES = ("dam_break", "drop_oscillation", "laplace_pressure", "hydrostatic", "momentum", "cube_to_sphere")
VARIANTS = ("accurate", "general")
# the surface-tension cases also run the accurate form with the paper's curvature force
SURFACE_CASES = ("drop_oscillation", "laplace_pressure", "cube_to_sphere")
EXTRA_CURVATURE = "paper"
