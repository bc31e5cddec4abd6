"""The bus as the harness sees it: the DBC and its codecs, E2E and the FW_CMD
seal, bus load, the candump record, and the node's parameters over the bus."""
