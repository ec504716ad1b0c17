# samples/: deterministic sample-media maker. Target: realbrush_samples, rb-samples.
