"""The paper's studies and the command line: Fig. 9, trapped modes, thermal spiral and
stability, the builtin scenario files, their summaries and plots."""
