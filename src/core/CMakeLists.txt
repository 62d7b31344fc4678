# core: errors, logging, seeding, thread pool, atomic files. No torch.
add_library(hyperrl_core STATIC archive.cpp blas.cpp fs.cpp log.cpp thread_pool.cpp)
target_include_directories(hyperrl_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                              $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(hyperrl_core PUBLIC spdlog::spdlog Threads::Threads ${CMAKE_DL_LIBS}
                      PRIVATE ZLIB::ZLIB)
