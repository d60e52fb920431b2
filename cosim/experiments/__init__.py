"""Experiments, one folder each, on the shared run-folder library (:mod:`.runfolder`)."""
