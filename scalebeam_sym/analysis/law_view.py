"""``sb.explain_law``: what the toolkit finds in a law written in a scene.

A thin layer over :func:`scalebeam_sym.model.law_explain.explain`: it takes the law's
text and constants, or a scene whose fluid is its own law, and gives the dict of
:func:`~scalebeam_sym.model.law_explain.explain`.
"""
from __future__ import annotations

from typing import Any, Mapping

from ..errors import InputError


def explain_law(scene_or_law: Any, constants: Mapping[str, float] | None = None
                ) -> dict[str, Any]:
    """What the toolkit finds in a viscosity law μ(γ̇) (Pa s, γ̇ in 1/s): its stress τ
    (Pa) as the film uses it, whether it enters the drag through μ or τ, the limits of
    μ and τ at rest, the rates (1/s) below which a series branch takes over and where
    the law is singular, at the given constants (SI).

    ``scene_or_law``: the law's text (with ``constants``), or a scene (name, path, dict
    or Scene) whose ``[fluid]`` is its own law.

    >>> e = explain_law("mu_p + tau_y/gamma_dot", {"mu_p": 0.125, "tau_y": 2.0})
    >>> e["enters_through"], e["stress_at_rest"]["expression"], e["stress_at_rest"]["value"]
    ('stress', 'tau_y', 2.0)
    """
    from ..model.law_explain import explain

    if isinstance(scene_or_law, str) and constants is not None:
        return explain(scene_or_law, constants)
    from ..evaluators import registry
    from ..scene.scene import Scene, load_scene

    scene = scene_or_law if isinstance(scene_or_law, Scene) else load_scene(scene_or_law)
    if not scene.custom:
        slots = registry.custom_slots()
        token, slot = next(iter(slots.items()))
        key = registry.variant_key(token)
        raise InputError(f"{key}: the scene has no law of its own to explain: valid "
                         f"{key} = {slot['variant']!r} with {token}.{slot['key']} = '<law>'",
                         key=key, value=scene.user.get(key), valid=repr(slot["variant"]))
    token, text, values, _ = scene.custom[0]
    slot = registry.custom_slots()[token]
    return explain(text, values, key=f"{token}.{slot['key']}")


def explanation_text(explanation: Mapping[str, Any]) -> list[str]:
    """:func:`explain_law`'s dict as lines for a terminal."""
    from ..model.law_explain import explanation_text as lines

    return lines(explanation)


__all__ = ["explain_law", "explanation_text"]
