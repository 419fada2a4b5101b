#include <iostream>

int main() {
  std::cout << "cavern\n";
  return 0;
}
