# core: errors, logging, seeding, thread pool, atomic files. No torch.
add_library(hyperrl_core STATIC fs.cpp log.cpp thread_pool.cpp)
target_include_directories(hyperrl_core PUBLIC ${PROJECT_SOURCE_DIR}/include ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(hyperrl_core PUBLIC spdlog::spdlog Threads::Threads)
