"""The in-process study: trials, cases, training, the experiment and its report."""
