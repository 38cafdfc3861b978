"""Effects: the physics a scene calls for, and nothing else.

The engine is assembled from the active effects only (engine.Engine): an
absent effect adds no call, no pair loop and no array. The scene implies its
effects (scene.Scene.implied_effects); ``[effects] disable`` switches some
off. The active list is stored in every output file (attribute ``effects``).
"""

EFFECTS = {
    "gravity": "body force m g on every particle; hydrostatic wall-ghost pressure",
    "walls": "mirror-particle walls and symmetry planes (slip), wall pair loop",
    "interface": "gas-liquid interface: contact-moving Riemann flux between phases, no mass flux",
    "muscl": "second-order MUSCL reconstruction of p and u within a phase (gradient pass)",
    "renormalization": "first-order consistent gradients: correction matrices B_i in A_ij",
    "shifting": "particle shifting in the transport velocity, none across the interface (shifting.py)",
}
