add_executable(cocarry-gmm main.cpp)
target_link_libraries(cocarry-gmm PRIVATE cocarry_learning CLI11::CLI11 cocarry_warnings)
install(TARGETS cocarry-gmm RUNTIME DESTINATION bin)
