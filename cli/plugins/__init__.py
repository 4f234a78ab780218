"""Plug-ins that put circlesub inside other tools (:mod:`circlesub.plugins.vpype`)."""
