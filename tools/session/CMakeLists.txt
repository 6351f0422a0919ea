# A run of several cocarry processes observed on the bus: used by the experiment and pipeline drivers.
add_library(cocarry_session STATIC session.cpp)
target_link_libraries(cocarry_session PUBLIC cocarry_include)
target_link_libraries(cocarry_session PUBLIC cocarry_bus cocarry_launch PRIVATE cocarry_warnings)
