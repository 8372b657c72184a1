# pyre_embed_text(OUT_CPP SYMBOL INPUT): compile a data file into the binary as a
# null-terminated string `extern const char SYMBOL[]` in namespace pyre::embedded,
# so the tools find their data without being installed.
function(pyre_embed_text out_cpp symbol input)
  add_custom_command(
    OUTPUT ${out_cpp}
    COMMAND ${CMAKE_COMMAND} -DINPUT=${input} -DOUTPUT=${out_cpp} -DSYMBOL=${symbol}
            -P ${PROJECT_SOURCE_DIR}/cmake/PyreEmbedScript.cmake
    DEPENDS ${input} ${PROJECT_SOURCE_DIR}/cmake/PyreEmbedScript.cmake
    COMMENT "Embedding ${input}")
endfunction()
