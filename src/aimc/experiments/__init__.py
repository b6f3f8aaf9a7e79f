"""Studies built on the toolkit: the paper's reproductions and the comparisons in docs/.

These are the only modules (with :mod:`aimc.cli`) that write files or print.
"""
