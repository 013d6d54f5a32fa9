"""Pieces of study files the tests share (docs/studies.md).

``SIDE_FORCE``: the epistemic axis over the two side-force models the project ships (the
paper-calibrated band and the smooth cylinder, each with its fade band), as
``examples/study_deployment.toml`` writes it.
"""

SIDE_FORCE = """[epistemic.side_force]
alternatives = [
  { name = "paper-calibrated", "aero.side_force_table" = "cylinder_cs_vs_re_paper", "aero.side_force_fade_mach" = [0.4, 1.0] },
  { name = "smooth cylinder", "aero.side_force_table" = "cylinder_cs_vs_re_smooth", "aero.side_force_fade_mach" = [0.4, 0.5] },
]
"""
