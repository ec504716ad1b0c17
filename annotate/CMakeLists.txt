# annotate/: exemplar processing. Target: realbrush_annotate, rb-annotate.
