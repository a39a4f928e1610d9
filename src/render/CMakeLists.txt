# src/render: every picture and table of a run, once (docs/architecture.md): the SVG writer, the
# four pictures and the CSV tables, above the engine and the codec. Contract in render.h.
add_library(archsim_render STATIC render_svg.c render_plots.c render_csv.c render_table.c
            render_phase.c render_cusp.c render_hysteresis.c)
target_include_directories(archsim_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(archsim_render PUBLIC archsim_codec PRIVATE archsim_warnings m)
