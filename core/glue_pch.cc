// The translation unit that builds mg_glue_pch's precompiled LibTorch header
// (core/CMakeLists.txt); it defines nothing.
