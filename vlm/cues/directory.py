"""Directory cue: a goal given as a staff name ("Dr. Lee") is a room the directory can name.

The staff directory (the paper's "queryable website") is a landmark of category ``directory``;
for a name goal, looking the name up tells the room, the most informative step there is.
"""

from __future__ import annotations

from reasonnav.vlm.cues import Cue, CueContext, Evidence, register_cue

DIRECTORY = "directory"
"""The staff directory's landmark category (registered by reasonnav.skills.directory)."""


@register_cue
class DirectoryCue(Cue):
    """A name goal with the directory not yet looked up: the directory is informative (kind ``directory``)."""

    name = "directory"
    default_trust = 1.0

    def observe(self, ctx: CueContext) -> list[Evidence]:
        """One ``directory`` evidence naming the unvisited directory landmarks, if the goal is a name."""
        if ctx.goal is not None:
            return []
        lookups = [i for i in ctx.candidates if ctx.lms[i].category == DIRECTORY]
        if not lookups:
            return []
        return [
            self.evidence(
                "directory",
                f"{ctx.name} is a name, not a room; the staff directory gives the room number",
                informative={i: 1.0 for i in lookups},
                landmark=lookups[0],
            )
        ]
