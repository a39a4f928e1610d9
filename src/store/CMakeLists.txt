# src/store: SQLite result cache and job queue (issue 4).
