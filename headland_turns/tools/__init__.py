"""
The command-line tools of headland_turns, for people at a terminal.

- ``cli``         ``python -m headland_turns plan | sweep | algorithm1``
- ``sweep``       auto against the paper's turns over a range of working widths
- ``report``      summaries and profile tables of a planned turn
- ``plotting``    the figure sheets
- ``field_demo``  the planner and the simulated tractor on a field (``make run``)
"""
