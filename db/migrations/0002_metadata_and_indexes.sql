-- Schema version 2: free-form metadata beside captures and annotations (EXIF, camera
-- properties, tool-specific marks), and indexes for the per-medium listings.
ALTER TABLE captures ADD COLUMN metadata_json TEXT NOT NULL DEFAULT '{}';
ALTER TABLE annotations ADD COLUMN extra_json TEXT NOT NULL DEFAULT '{}';
CREATE INDEX exemplars_by_capture ON exemplars (capture_id);
CREATE INDEX annotations_by_before ON annotations (before_capture_id);
CREATE INDEX captures_by_calibration ON captures (calibration_id);
