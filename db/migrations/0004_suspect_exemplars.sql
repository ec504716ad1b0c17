-- Schema version 4: an extracted exemplar whose quality figures are over a limit is suspect
-- (suspect_reason says which) and is not painted with until the person accepts it
-- (accepted = 1). The state column keeps 'extracted' for these: its CHECK cannot be widened
-- without rebuilding the table, and a rebuild under foreign keys would cascade-delete the
-- annotations and derived data. The library presents state 'suspect' for
-- state = 'extracted' AND suspect_reason <> '' AND accepted = 0.
ALTER TABLE exemplars ADD COLUMN suspect_reason TEXT NOT NULL DEFAULT '';
ALTER TABLE exemplars ADD COLUMN accepted INTEGER NOT NULL DEFAULT 0 CHECK (accepted IN (0, 1));
