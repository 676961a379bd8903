"""What a run leaves behind, whatever the tracker: the record schema (:mod:`.schema`), the files
every run writes (:mod:`.artifacts`) and the interface commands read runs through
(:mod:`.store`)."""
