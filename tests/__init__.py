"""The test suite, one folder per layer of docs/architecture.md: schemes/ (the numeric
core), io/ (readers, writers, atomic outputs), jobs/ (the runner and its steps), cli/
(the commands end to end, hostile input, packaging), golden/ (golden outputs, also
under other CPU settings); helpers/ is what they share."""
