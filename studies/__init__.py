"""Studies: the research behind the product's choices (the gain search, the speed-channel
diagnosis). Run from the repository as ``python -m studies.NAME``; not part of the installed
package, and nothing in ``slipguard`` imports them. They use the shipped filter and change the
generated code only through its parameters."""
