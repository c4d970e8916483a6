# Make targets of the workflow; the Makefile includes this file (it defines STAMP and BIN).
#   make workflow-run                    the default config (config/config.yaml): Figs. 28, 12(a),
#                                        12(b), 27 and a 2-D chaos map, each also in dry friction,
#                                        and their disagreement maps (config/README.md: the cost)
#   make workflow-run CONFIG=config/test.yaml CORES=4
# A run that was stopped resumes where it stopped: finished chunks are kept.
CORES ?= 2
CONFIG ?=

.PHONY: workflow-run

workflow-run: $(STAMP)
	PATH="$(abspath $(BIN)):$$PATH" $(BIN)/snakemake --cores $(CORES) --rerun-incomplete \
		$(if $(CONFIG),--configfile $(CONFIG))
	@echo "Figures: results/NAME/figures/ (atlases: results/NAME/atlas.nc, summaries: results/NAME/summary.txt)"
