"""Fleet log ingestion: a Zenoh -> MCAP recorder, and import of existing logs."""
