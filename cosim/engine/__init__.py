"""The compiled engine: the C inner loop of the fixed-step masters, its programs and build."""
