"""The free and forced vibration in one compiled call: ``ringdown.c`` and its binding.

``ringdown.c`` is ordinary C (no formula of the model): the span quadrature, modal sums
and the DOP853 integrator with its events, calling the generated array loops of the
effects' terms through function pointers (:mod:`.modal`).
"""
