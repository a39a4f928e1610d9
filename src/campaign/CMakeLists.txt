# src/campaign: what every campaign (a planned set of ordinary cached runs: sweeps, chains,
# studies, fits) shares above the codec and the store (docs/architecture.md): the grid axes of
# `archsim sweep --grid` / POST /v1/sweeps, the sweep table's row producer and its lines, a
# continuation step (contract in campaign.h); and the cusp surface: its plan, its branches and
# folds, its tables (cusp.h). Used by the CLI and the daemon alike.
add_library(archsim_campaign STATIC campaign_axis.c campaign_row.c campaign_cusp.c
            campaign_cusp_plan.c campaign_cusp_table.c campaign_sweep.c)
target_include_directories(archsim_campaign PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(archsim_campaign PUBLIC archsim_store archsim_render archsim_codec
  PRIVATE archsim_warnings m)
