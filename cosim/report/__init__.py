"""``cosim report``: the thesis's figures reproduced, as one static HTML site.

Modules, one concern each: :mod:`.section` (the contract a figure's section fulfils),
:mod:`.figures` (the sections, discovered), :mod:`.runner` (the scenarios' runs, cached),
:mod:`.cache_entry` (a cached run's record and checks), :mod:`.folders` (the site and cache
folders, written without following a link),
:mod:`.metrics` (the standard tracking metrics), :mod:`.plots` (matplotlib SVG and PNG),
:mod:`.pages` (the errata and tracking-range pages from Markdown), :mod:`.provenance`
(commit, versions, machine, wall times), :mod:`.outcome` (what a build produced, section by
section), :mod:`.html` (the page) and :mod:`.engine` (the whole report, as the command line
runs it).
"""
