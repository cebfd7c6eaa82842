"""Cue models for the offline reasoner: each reads one kind of evidence from the snapshot.

A cue is a small function of the snapshot's landmarks and the goal's label that says what that
evidence implies (landmarks it rules out, a direction to go). The reasoner combines them; a new
cue is a new module here plus its use in :mod:`reasonnav.vlm.reasoner`.
"""
