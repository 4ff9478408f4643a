"""The symbolic model: the only place where physics is written.

SymPy only: kinematics, rheology, energies, the effects registry, groups, M̄ and the phase
forms of a sine load, and the safe parser of a law written in a scene.  It imports
nothing of the package but ``errors`` and ``symbols``; derive reads it to emit
``generated/``, and at run time only the 50-digit references and a scene's own law reach it.
"""
