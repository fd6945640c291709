"""``cosim report``: the thesis's figures reproduced, as one static HTML site.

Modules, one concern each: :mod:`.section` (the contract a figure's section fulfils),
:mod:`.figures` (the sections, discovered), :mod:`.runner` (the scenarios' runs, cached),
:mod:`.metrics` (the standard tracking metrics), :mod:`.plots` (matplotlib SVG and PNG),
:mod:`.pages` (the errata and tracking-range pages from Markdown), :mod:`.provenance`
(commit, versions, machine, wall times), :mod:`.html` (the page) and :mod:`.engine` (the whole
report, as the command line runs it).
"""
